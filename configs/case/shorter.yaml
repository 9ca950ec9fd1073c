# Weights b1 (length), b2 (threats), b3 (altitude), b4 (smoothness).
name: shorter
weights: [1, 1, 10, 1]
