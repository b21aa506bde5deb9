# module correct: see docs/architecture.md (not built yet)
