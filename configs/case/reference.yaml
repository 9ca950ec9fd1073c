# Weights b1 (length), b2 (threats), b3 (altitude), b4 (smoothness).
name: reference
weights: [5, 1, 10, 1]
