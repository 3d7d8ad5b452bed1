"""Problem definitions as data: one TOML file per problem (see README)."""
