"""The benchmark suite: instances, tracks, the leaderboard and its statistics."""
