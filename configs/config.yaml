# spso-jax: one static SPSO plan on the chosen terrain, printing its cost terms.
defaults:
  - terrain: synthetic
  - case: base
  - _self_

seed: 0            # PRNG seed of the optimiser
n_nodes: 10        # free nodes N between start and goal
population: 500    # particles
iterations: 200
update_groups: null  # global best updated after each of these groups of particles (null: groups of ~10)
