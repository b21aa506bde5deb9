# module predict: see docs/architecture.md (not built yet)
