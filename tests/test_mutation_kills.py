"""Tests written to kill surviving mutants (scripts/mutation, benchmarks/mutation.md): each
pins a requirement that the rest of the suite left open."""
