# module estimate: see docs/architecture.md (not built yet)
