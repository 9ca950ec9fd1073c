# Weights b1 (length), b2 (threats), b3 (altitude), b4 (smoothness).
name: base
weights: [1, 5, 10, 1]
