# Adapter-only: the adapter's architecture alone as the critic, from scratch.
defaults:
  - /model/layers/adapter_only@_here_
  - _self_
