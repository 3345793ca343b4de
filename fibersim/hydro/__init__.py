"""The hydrodynamic levels' kernels: mobilities, resistances and their dispatch (registry: `fibersim.levels`).

* `velocity`: the bead velocity at every level, dispatched on the level's code; the free-draining, RPY and FTS
  levels themselves (`rpy`, `stresslets`, `wall_images` with its generated `_wall_image_kernel`).
* `stokesian`: Stokesian dynamics (``sd``): the FTS far field plus the pair and wall lubrication of
  `lubrication`, `pair_lubrication`, `pair_far_field` and `wall_lubrication`.
* `multiblob`: each bead a shell of blobs (``mbsd``, ``mbsd42``).
* `multirate`: ``mbsd-mr``, ``sd`` plus ``mbsd``'s many-body correction refreshed only when the beads have moved.
"""
