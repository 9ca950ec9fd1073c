# A first look: eight instances (two paper cases, six generated, 15 and 30 threats), small budgets.
instances: quick
seeds: 10
population: 100       # particles (GA: individuals) of a static plan
evaluations: 5100     # 100 x 50
dynamic_instances: [paper-base, gen01]
dynamic_seeds: 10
dynamic_population: 50
dynamic_evaluations: 1050  # 50 x 20
motion_radius: [50.0, 100.0, 200.0]
one_evosax_program: true   # the evosax strategies of a track compile as one program
cost_kernel: compact       # the optimizers' cost kernel: about half the compile time of unrolled
optimization_level: 1      # XLA's backend optimisation level: 1 compiles faster and runs slower
