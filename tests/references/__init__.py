"""Independent reference implementations the tests compare the compiled kernels against."""
