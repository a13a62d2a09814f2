"""Where independent tasks run (`executors`) and how long work shows its progress (`progress`)."""
