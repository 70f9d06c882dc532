# Evaluation programs over ../shared/data (C++ tools that link the library).
