"""Images in: read them, find their stars, and render simulated ones."""
