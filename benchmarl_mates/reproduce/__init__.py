"""The paper's experiments as Hydra multiruns: ``job`` runs one (method, seed, cell),
``progress`` lists a sweep's runs, ``aggregate`` turns finished runs into a figure's
table and PNG. The scripts in the repository's ``reproduce/`` call these."""
