"""Storage: the SQLite schema and its migrations (``db``), trial records (``store``) and the
model catalogue (``catalog``). Everything that reads or writes the database file sits here, so
``harness.recognition`` below it stays pure geometry and matching, and the runs above it
(``runner``, ``recognize``, ``episode``, the commands) store through it."""
