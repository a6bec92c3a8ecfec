# agents/fuzzy/: fuzzy inference systems loaded from .fis data files.
