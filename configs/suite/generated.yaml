# The 56 generated instances, static track only, at the paper's budget.
instances: generated
seeds: 30
population: 500       # particles (GA: individuals) of a static plan
evaluations: 100500
dynamic_instances: []
dynamic_seeds: 10
dynamic_population: 100
dynamic_evaluations: 5100
motion_radius: [50.0, 100.0, 200.0]
