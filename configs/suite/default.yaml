# The default leaderboard: the paper's four cases and the 56 generated instances (spso_jax.suite).
instances: default    # a suite name (default, paper, generated, quick), instance names a,b,..., or a yaml file
seeds: 30             # static plans per instance and optimizer
population: 500       # particles (GA: individuals) of a static plan
evaluations: 100500   # evaluations per static plan, population x (iterations + 1): the paper's 500 x 200
dynamic_instances: [paper-base, paper-safer, paper-shorter, paper-safest]  # also flown on the dynamic track
dynamic_seeds: 10     # flights per dynamic instance, radius and optimizer
dynamic_population: 100
dynamic_evaluations: 5100  # evaluations per plan of a flight (100 x 50)
motion_radius: [50.0, 100.0, 200.0]
one_evosax_program: false  # true: the evosax strategies of a track compile as one program (small budgets)
cost_kernel: unrolled      # the optimizers' cost kernel: unrolled (fast to run) or compact (fast to compile)
optimization_level: null   # XLA's backend optimisation level, 0 to 3 (null: XLA's default; 1: faster compiles)
