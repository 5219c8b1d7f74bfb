# Offline tools: identification, plots, the lcm-spy launcher.
