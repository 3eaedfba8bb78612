# Filled in by the generator module.
