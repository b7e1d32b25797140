"""What a run did: its summary metrics, and the singularities along the desired path."""
