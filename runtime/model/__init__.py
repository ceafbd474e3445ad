"""The rotor model: its dataclasses, the TOML reader and writer, and the element code it names."""
