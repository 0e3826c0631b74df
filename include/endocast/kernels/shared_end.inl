// Undefines the words of the shared source (kernels/shared_begin.inl) after a struct has
// included its kernels, so that none of them leaks into the code that includes endocast.
#undef ENDOCAST_INSIDE_SHARED_KERNELS
#undef ENDOCAST_FN
#undef ENDOCAST_CONST
#undef ENDOCAST_OUT
#undef ENDOCAST_INOUT
#undef ENDOCAST_SHARED_SOURCE
