# tests for apps/ (added by its issue)
