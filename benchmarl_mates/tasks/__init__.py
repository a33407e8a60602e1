"""tasks of benchmarl-mates."""
