"""transfer of benchmarl-mates."""
