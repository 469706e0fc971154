# tests for sim/ (added by its issue)
