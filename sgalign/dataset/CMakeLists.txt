# Filled in by the dataset module.
