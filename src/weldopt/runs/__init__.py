"""A plan run: the stages chained, the plan folder and its files, read back."""
