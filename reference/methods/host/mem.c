// Memory-bound loop: read-modify-write sweeps over a buffer of N MB.
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
int main(int argc,char**argv){
  long mb=atol(argv[1]); long n=mb*1024*1024/8; double*x=malloc(n*8); for(long i=0;i<n;i++)x[i]=i;
  long sweeps=(long)(40000/mb);
  struct timespec t0,t1; clock_gettime(CLOCK_MONOTONIC,&t0);
  for(long s=0;s<sweeps;s++) for(long i=0;i<n;i++) x[i]=x[i]*0.999+1.0;
  clock_gettime(CLOCK_MONOTONIC,&t1);
  printf("%ld MB x %ld: %.3f s (%.6f)\n",mb,sweeps,(t1.tv_sec-t0.tv_sec)+(t1.tv_nsec-t0.tv_nsec)*1e-9,x[n/2]);
  return 0;
}
