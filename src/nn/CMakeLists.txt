# module nn: see docs/architecture.md (not built yet)
