"""MJCF models of bipedmj, shipped as package data (this folder is the package bipedmj.models)."""
