"""Rotor-free numerical methods: continuation, shooting, limit cycles, harmonic balance."""
