"""Drake Diagrams: the builders that wire the LeafSystems, the logs, and running a case with Drake's Simulator."""
