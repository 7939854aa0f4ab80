//! LLM backends: an OpenAI-compatible chat client with retries, constrained output and a content-addressed cache.
