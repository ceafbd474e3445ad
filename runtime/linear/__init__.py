"""Linear analyses about a speed: modes, Campbell diagrams, unbalance response."""
