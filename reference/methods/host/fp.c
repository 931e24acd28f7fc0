// Compute-bound loop (8 independent FP chains, no memory traffic): seconds for a fixed count.
#include <stdio.h>
#include <time.h>
int main(void){
  double a[8]={1,1.1,1.2,1.3,1.4,1.5,1.6,1.7};
  struct timespec t0,t1; clock_gettime(CLOCK_MONOTONIC,&t0);
  for(long i=0;i<400000000L;i++){ for(int k=0;k<8;k++) a[k]=a[k]*0.9999999+1e-7; }
  clock_gettime(CLOCK_MONOTONIC,&t1);
  double s=0; for(int k=0;k<8;k++) s+=a[k];
  printf("%.3f s (checksum %.6f)\n",(t1.tv_sec-t0.tv_sec)+(t1.tv_nsec-t0.tv_nsec)*1e-9,s);
  return 0;
}
