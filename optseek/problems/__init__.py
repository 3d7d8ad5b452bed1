"""Problem definitions as data: one TOML file per problem (see docs/guide/reference.md)."""
