// Concrete pipeline wiring (filled in by the pipeline work).
