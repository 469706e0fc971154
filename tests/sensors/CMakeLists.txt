# tests for sensors/ (added by its issue)
