"""The paper reproduced end to end (`reproduce`): its claims checked on the bundled data."""
