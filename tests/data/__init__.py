"""Reference numbers the tests compare against (see README.md and MANIFEST.json here)."""
