# tests for render/ (added by its issue)
