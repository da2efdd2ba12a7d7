"""The determination's and the diagnosis' pages and Markdown tables, written from their results."""
