# Weights b1 (length), b2 (threats), b3 (altitude), b4 (smoothness).
name: safer
weights: [1, 100, 10, 1]
