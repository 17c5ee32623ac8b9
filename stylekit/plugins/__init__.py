"""Built-in algorithms, one stage family per module, each registered as a plugin."""
