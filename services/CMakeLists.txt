# services: components arrive with later issues (DESIGN.md §2).
