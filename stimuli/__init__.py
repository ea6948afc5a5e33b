"""What the world shows: maze layouts (files and generators), later faces and object sets."""
