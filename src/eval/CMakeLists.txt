# module eval: see docs/architecture.md (not built yet)
