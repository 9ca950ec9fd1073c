# Weights b1 (length), b2 (threats), b3 (altitude), b4 (smoothness).
name: safest
weights: [1, 500, 10, 1]
