# module perception: see docs/architecture.md (not built yet)
