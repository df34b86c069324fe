"""The paper's analyses, one module per figure or study (discovered and run by `trainss.harness.reproduce`)."""
