# Google Benchmark programs (filled by later work)
