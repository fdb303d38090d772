"""The engine: time representation, random streams, buffers and the compiled run loop."""
