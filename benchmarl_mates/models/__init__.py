"""models of benchmarl-mates."""
