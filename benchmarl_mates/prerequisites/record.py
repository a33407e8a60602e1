"""``prerequisites.json``, in each experiment folder: every input the run was built on,
known by its content (``digests.py``), so that whatever rebuilds the run (the evaluator, the
inspection) compares before it reuses.

    {"solo": {"path": <absolute>, "sha256": <hex>, "frames": <the checkpoint's own counter>,
              "from_cache": <a cache entry's, or given as solo.checkpoint>},
     "expert": {...},                                      # the checkpoints, by kind
     "model.checkpoint": {"path": ..., "sha256": ..., "frames": ...},    # one given on a model config
     "solo.policy": {"source": <absolute file>, "path": ..., "sha256": ...},   # a TorchScript file
     "solo.critic": {"source": <package.module:function>, "state_sha256": <hex>},  # a factory
     "demonstrations": {"path": ..., "sha256": ..., "transitions": <n>},  # PegMARL's, of the solo checkpoint
     "plan": {"path": <the job's plan.json>, "sha256": ...}}  # what the run read (plan.py), as its job wrote it

A file written before inputs had digests holds ``{kind: path}``; it is read as records
without digests, which :func:`compare_inputs` refuses (one rule with ``run.json``'s).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Dict

from benchmarl_mates.atomic_write import write_text_atomically
from benchmarl_mates.checkpoints import load_checkpoint
from benchmarl_mates.digests import ChangedInputError, file_record, is_sha256, missing_digest, tensors_sha256
from benchmarl_mates.models.external_network import load_module

PREREQUISITES_FILE = "prerequisites.json"
#: the kinds of prerequisite checkpoints (the other entries are outside networks, by setting, and derived files)
CHECKPOINT_KINDS = ("solo", "expert")
#: checkpoints given on a model config, recorded by that setting (passed back as it)
GIVEN_CHECKPOINTS = ("model.checkpoint", "critic_model.checkpoint")
#: files made from the recorded checkpoints (no setting gives them): recorded by path and sha256
DERIVED_RECORDS = ("demonstrations",)
#: the plan's file (``plan.py``), written by the job beside its ``.hydra`` record
PLAN_FILE = "plan.json"
#: the run's own plan, by its digest: no input, so no rebuild takes it; its readers compare it (``plan.read_plan``)
PLAN_RECORD = "plan"
#: records no setting gives (the run made them): never passed back to a rebuild as a setting
MADE_BY_THE_RUN = (*DERIVED_RECORDS, PLAN_RECORD)
#: the fields of a record that are text where present (a checkpoint's ``path``, a network's ``source``, required)
RECORD_TEXT = frozenset({"path", "source", "sha256", "state_sha256"})


def checkpoint_record(checkpoint: str | Path) -> Dict:
    """A checkpoint's record: its absolute path, sha256 and own frame counter."""
    record = file_record(checkpoint)
    state = load_checkpoint(checkpoint).get("state", {})
    return {**record, "frames": state.get("total_frames")}


def outside_network_record(source: str, setting: str) -> Dict:
    """An outside network's record: a file's digest, or a factory's module state as built."""
    path = Path(source).expanduser()
    if path.is_file():
        return {"source": str(path.resolve()), **file_record(path)}
    return {"source": source, "state_sha256": tensors_sha256(load_module(source, setting))}


def write_prerequisites(folder: str | Path, records: Dict[str, Dict]) -> None:
    write_text_atomically(Path(folder) / PREREQUISITES_FILE, json.dumps(records, indent=1))


def read_prerequisites(folder: str | Path) -> Dict[str, Dict]:
    """The records of experiment folder ``folder`` (``{}`` where it has no file); an older
    file's paths as records without digests."""
    path = Path(folder) / PREREQUISITES_FILE
    if not path.is_file():
        return {}

    def unreadable(why: str) -> ChangedInputError:
        return ChangedInputError(f"{path} cannot be read ({why}): restore it, or train the run again.")

    try:
        records = json.loads(path.read_text())
    except ValueError as error:
        raise unreadable(str(error)) from None
    if not isinstance(records, dict):
        raise unreadable(f"a {type(records).__name__}, not a record of each input by name")
    records = {k: {"path": v} if isinstance(v, str) else v for k, v in records.items()}
    for name, record in records.items():
        if not isinstance(record, dict):
            raise unreadable(f"{name}: {record!r} is not a record")
        needed = "path" if name in CHECKPOINT_KINDS + GIVEN_CHECKPOINTS + MADE_BY_THE_RUN else "source"
        for field in sorted({needed} | (RECORD_TEXT & set(record))):
            if not isinstance(record.get(field), str):
                raise unreadable(f"{name}: its {field} is {record.get(field)!r}, not text")
        for field in sorted({"sha256", "state_sha256"} & set(record)):
            if not is_sha256(record[field]):
                raise unreadable(f"{name}: its {field} is {record[field]!r}, not a sha256 (64 hex digits)")
    return records


def compare_inputs(recorded: Dict[str, Dict], rebuilt: Dict[str, Dict], where: str, fix: str) -> None:
    """Refuses a rebuilt run whose inputs are not the recorded ones (``where``: the record's
    file): the same entries, each with the same digests; an entry without one is refused, as
    a cache record without one is (``digests.missing_digest``). The run's own plan is no
    input: its readers compare it (``plan.read_plan``)."""
    recorded, rebuilt = ({k: v for k, v in records.items() if k != PLAN_RECORD} for records in (recorded, rebuilt))
    if set(rebuilt) - set(recorded) == set(DERIVED_RECORDS) and set(recorded) < set(rebuilt):
        # derived from the recorded solo checkpoint (by its sha256), which is compared below
        print(f"[benchmarl-mates] {where} was written before demonstrations were recorded: they are the recorded solo "
              "checkpoint's, compared by its sha256", flush=True)
        rebuilt = {k: v for k, v in rebuilt.items() if k not in DERIVED_RECORDS}
    if set(recorded) != set(rebuilt):
        raise ChangedInputError(f"The run was built on {sorted(recorded) or 'no prerequisite'} ({where}), rebuilt "
                                f"it takes {sorted(rebuilt) or 'none'}: {fix}.")
    for name, record in recorded.items():
        digests = [k for k in ("sha256", "state_sha256") if k in record]
        if not digests:
            raise ChangedInputError(missing_digest(where, f"{name} ({record.get('path') or record.get('source')})",
                                                   "Train the run again (its records then hold every input's "
                                                   "sha256)."))
        for key in digests:
            if str(rebuilt[name].get(key)).lower() != record[key].lower():
                shown = record.get("path") or record.get("source")
                raise ChangedInputError(
                    f"{name} ({shown}) is not what the run was built on ({key} {record[key][:12]}... in {where}, "
                    f"{str(rebuilt[name].get(key))[:12]}... now): it was replaced or changed since. {fix}.")
