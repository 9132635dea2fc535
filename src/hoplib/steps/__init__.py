"""The pipeline's file steps: read a rule's inputs, call the library, write its outputs atomically.  The
workflow scripts call these; nothing in the library imports them."""
