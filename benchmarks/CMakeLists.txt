# Google Benchmark programs: see issue 3.
