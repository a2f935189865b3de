"""The reproduction of the article, split by table."""
