"""Experiments: the paper's runs assembled from the library, as the notebooks call them."""
