# render module: sources are added by its issue.
