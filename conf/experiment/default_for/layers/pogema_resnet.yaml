defaults:
  - /experiment/mates@_here_
