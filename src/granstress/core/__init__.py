"""Foundation layer: named errors, tolerances and linear algebra, JSON conversion.

Every other layer imports from here; this layer imports nothing else of granstress.
"""
