"""Genetic-algorithm real-time glide guidance with point-mass prediction."""
