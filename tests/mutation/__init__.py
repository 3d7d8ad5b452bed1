"""Mutation testing tools (not collected by pytest; see ``make mutate``)."""
