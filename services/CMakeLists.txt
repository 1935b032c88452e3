# filled in by the services work
