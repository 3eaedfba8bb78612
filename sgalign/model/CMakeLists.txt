# Filled in by the model module.
