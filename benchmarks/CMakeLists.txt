# Benchmark programs (Google Benchmark). Figures they produce are recorded in docs/.
