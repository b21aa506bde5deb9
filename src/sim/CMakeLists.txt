# module sim: see docs/architecture.md (not built yet)
