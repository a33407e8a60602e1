"""Prerequisite runs: experiments another run needs (the solo phase), cached."""
