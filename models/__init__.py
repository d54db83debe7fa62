"""MJCF scenes shipped with macob (importable as `macob.models` for package data)."""
