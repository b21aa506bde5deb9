# module data: see docs/architecture.md (not built yet)
