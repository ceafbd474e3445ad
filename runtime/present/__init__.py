"""What a person or another tool reads: plots and result files."""
